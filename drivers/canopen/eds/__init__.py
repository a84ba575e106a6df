"""The EDS files shipped with the CANopen drivers (data only: see drivers.canopen.eds_path)."""
