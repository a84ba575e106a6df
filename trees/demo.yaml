# A dry run of the ironing loop's shape with stand-in behaviours: no hardware needed.
#
#   ironing run trees/demo.yaml --fast       (hardware: none below picks trees/hardware/none.yaml)
#   ironing debug trees/demo.yaml --fast     (step through it; try `break main/iteration/scan/capture`)
#
# It shows the constructs of ironing-tree/1 (docs/trees.md): subtrees with their own blackboard
# scope and remapped ports, a loop with repeat/until, a while guard, retry, a timeout on the
# executive's clock (a slow homing gives up after 1 s and a fallback takes over), a parallel,
# skip_if, hooks, an inverter node and conditions.
format: ironing-tree/1
doc: Dry run of scan -> act -> re-scan until no wrinkle is left (stand-in behaviours).
main: main
hardware: none                     # the profile to use when --hardware is not given: no devices
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - type: sequence
          name: init
          memory: true
          children:
            - {type: SetValue, name: wrinkles, ports: {value: 3, key: "{wrinkles}"}}
            - {type: SetValue, name: estop, ports: {value: false, key: "{estop}"}}
            - {type: Log, name: hello, ports: {message: "dry run: 3 wrinkles to iron"}}
        - type: subtree
          name: iteration
          tree: Iteration
          ports: {wrinkles: "{wrinkles}", passes: "{passes}"}
          until: {key: wrinkles, op: "<=", value: 0}
          repeat: 6                       # give up (FAILURE) after 6 iterations
          while: {key: estop, op: "==", value: false}
        - type: subtree
          name: report
          tree: Report
          ports: {passes: "{passes}"}

  Iteration:
    doc: One pass of the loop - scan, then iron one wrinkle if there is one.
    ports:
      wrinkles: {direction: in, type: int, doc: wrinkles left (read and written)}
      passes: {direction: out, type: int, doc: passes done so far}
    root:
      type: sequence
      memory: true
      children:
        - type: subtree
          name: scan
          tree: Scan
          ports: {frames: 4, done: "{scanned}"}
        - type: selector
          name: act
          memory: true
          children:
            - type: sequence
              name: iron_one
              memory: true
              children:
                - {type: condition, name: has_wrinkles, check: {key: wrinkles, op: ">", value: 0}}
                - type: inverter            # a decorator node (the attribute form: inverter: true)
                  name: estop_clear
                  child: {type: condition, name: estopped, check: {key: "@estop", op: "==", value: true}}
                - {type: Wait, name: press, ports: {seconds: 0.5}, timeout: 2.0}
                - type: Increment
                  name: ironed
                  ports: {step: -1, value: "{wrinkles}", result: "{wrinkles}"}
            - {type: Log, name: nothing_to_do, ports: {message: no wrinkle left}}
        - type: Increment
          name: count_pass
          ports: {value: "{passes}", result: "{passes}"}

  Scan:
    doc: Home the mount (once per instance), then capture and light in parallel.
    ports:
      frames: {direction: in, type: int, default: 3, doc: frames to fuse}
      done: {direction: out, type: bool, doc: true once a scan is complete}
    root:
      type: sequence
      memory: true
      children:
        - type: selector
          name: home
          memory: true
          skip_if: {key: homed, op: "==", value: true}
          on_success: {set: {homed: true}, log: mount homed}
          children:
            - {type: Wait, name: slow_home, ports: {seconds: 5.0}, timeout: 1.0}
            - {type: Wait, name: quick_home, ports: {seconds: 0.2}}
        - type: parallel
          name: capture_all
          policy: all
          synchronise: true
          children:
            - {type: FailTimes, name: capture, ports: {times: 1, ticks: 2}, retry: 3}
            - {type: Wait, name: lights, ports: {seconds: 0.3}}
        - {type: SetValue, name: mark_done, ports: {value: true, key: "{done}"}}

  Report:
    ports:
      passes: {direction: in, type: int}
    root:
      type: sequence
      memory: true
      children:
        - {type: condition, name: clear, check: {all: [{key: passes, op: ">=", value: 1}, {key: "@wrinkles", op: "==", value: 0}]}}
        - {type: Log, name: done, ports: {message: cloth clear}}
