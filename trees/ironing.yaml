# The ironing mission (Li et al., ICRA 2016): scan -> analyse -> pull bumps or iron wrinkles -> re-scan,
# until the cloth is clear or nothing more can be done, at most `repeat` iterations.
#
#   ironing run trees/ironing.yaml --fast --report out/        (simulator, default scenario)
#   ironing run trees/ironing.yaml --scenario tests/scenarios/six_wrinkles.yaml --fast
#   ironing debug trees/ironing.yaml --fast                     (try: break mission/run/iteration/act/iron/execute)
#
# Mission-wide state lives in the root scope: @iteration (count), @iterations (one record each, for the
# report), @finished, @outcome ("clear", "left: N" with the reasons in the records, or "failed") and
# @planned_contacts (the iron's planned contacts with the cloth: the only ones it makes).
format: ironing-tree/1
doc: Scan, analyse, pull bumps first, then iron wrinkles, re-scan; until the cloth is clear.
main: Mission
hardware: sim
include: [scan.yaml, act.yaml]
trees:
  Mission:
    doc: The loop, with a safe stop on any failure.
    root:
      type: selector
      memory: true
      children:
        - type: sequence
          name: run
          memory: true
          children:
            - type: subtree
              name: iteration
              tree: Iteration
              repeat: 4                     # the iteration limit: then the mission fails with what is left
              until: {key: "@finished", op: "==", value: true}
            - {type: MissionOutcome, name: outcome, ports: {outcome: "{@outcome}"}}
        - type: sequence
          name: safe_stop
          memory: true
          children:
            - {type: SafeStop, name: stop}
            - {type: Fail, name: failed, ports: {message: "mission stopped safely after a failure"}}

  Iteration:
    doc: One scan-analyse-act pass.
    root:
      type: sequence
      memory: true
      on_failure: {set: {"@outcome": "failed"}}   # a fault, not "left": the reasons are in the errors
      children:
        - type: BeginIteration
          name: begin
          ports: {iteration: "{@iteration}", next: "{@iteration}"}
        - type: subtree
          name: scan
          tree: Scan
          retry: 3                          # transient faults (a dropped frame, one CAN timeout): scan again
          ports: {depth_frames: "{depth_frames}", light_images: "{light_images}", references: "{references}"}
        - type: RecordScan
          name: record
          ports: {directory: "", iteration: "{@iteration}"}
        - {type: AnalyzeSurface, name: analyse}
        - type: subtree
          name: act
          tree: Act
          ports:
            analysis: "{analysis}"
            history: "{@iteration_details}"
            plan: "{plan}"
            pull_plan: "{pull_plan}"
            iron_plan: "{iron_plan}"
            pulled: "{pulled}"
            pull_skipped: "{pull_skipped}"
            ironed: "{ironed}"
            iron_skipped: "{iron_skipped}"
            contacts: "{@planned_contacts}"
        - type: EndIteration
          name: end
          ports:
            iteration: "{@iteration}"
            contacts: "{@planned_contacts}"
            iterations: "{@iterations}"
            records: "{@iterations}"
            details: "{@iteration_details}"
            details_out: "{@iteration_details}"
            finished: "{@finished}"
            outcome: "{@outcome}"
