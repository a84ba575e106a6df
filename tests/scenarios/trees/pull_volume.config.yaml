pull_volume: 3.0e-5   # m^3: a bump above 30 cm^3 is pulled, whatever its height
