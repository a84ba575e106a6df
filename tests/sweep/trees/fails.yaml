# A tree that fails like the mission does: a leaf fails (three times, under a retry), then a safe-stop
# branch runs for a while and fails on purpose. The cause of the failure is the leaf, not the safe stop.
format: ironing-tree/1
doc: Fails three times, then stops "safely".
main: main
hardware: none
trees:
  main:
    root:
      type: selector
      memory: true
      children:
        - type: sequence
          name: run
          memory: true
          children:
            - {type: Wait, name: work, ports: {seconds: 0.3}}
            - {type: Fail, name: boom, ports: {message: "DeviceFault: mount/pan: drive in FAULT"}, retry: 3}
        - type: sequence
          name: safe_stop
          memory: true
          children:
            - {type: Wait, name: lift, ports: {seconds: 0.5}}
            - {type: Fail, name: failed, ports: {message: "mission stopped safely after a failure"}}
