# Acting on an analysis: plan the iteration (bumps first: ironing a bump makes new wrinkles; when no bump can be
# pulled, every wrinkle clear of the bumps still standing), then do it. Included by ironing.yaml.
# A failed pull fails the iteration (the mission stops safely): it never falls through to ironing.
format: ironing-tree/1
trees:
  Act:
    doc: Plan the pulls or the ironing of this iteration, then run them.
    ports:
      analysis: {direction: in, type: any, doc: the analysis of this iteration}
      history: {direction: in, type: list, default: [], doc: the earlier iterations' analyses and plans}
      plan: {direction: out, type: any, doc: "the iteration's plan: pull or iron, and what is left"}
      pull_plan: {direction: out, type: any, doc: the pulls planned (none when the iteration irons)}
      iron_plan: {direction: out, type: any, doc: the ironing actions planned (none when the iteration pulls)}
      pulled: {direction: out, type: list, doc: pulls done}
      pull_skipped: {direction: out, type: list, doc: pulls the controller could not do}
      ironed: {direction: out, type: list, doc: ironing actions done}
      iron_skipped: {direction: out, type: list, doc: ironing actions the controller could not do}
      contacts: {direction: out, type: int, doc: planned contacts of the iron made so far (read and written)}
    root:
      type: sequence
      memory: true
      children:
        - type: PlanActions
          name: plan
          # a 1.2 s press leaves < 10% of a wrinkle (the simulator's rule, exp(-t / 0.6 s), pressing in and out
          # included). 1.7 s (~4%) was tried: the extra iteration of seeds 200 and 201 (ironing sweep --random 8
          # --seed 200) stayed, each a slide's residual seen again (4.8 mm slid once keeps 0.38 mm), and every
          # press took 0.5 s more. A slide at 0.2 m/s covers each point 1.2 s, as long as a press (the iron's
          # 24 cm at 0.2 m/s; the simulator's slide takes the same 92% off a point at any speed, one pass),
          # running a quarter of the iron (6 cm) past each end (its ends 0.9 s)
          # repass_height: a wrinkle standing 1.6 mm or more in the fused height map (perception's standing
          # height, which reads a narrow wrinkle at a third to a half of its height) is pressed twice as long in
          # one contact: a later scan saw what one press left of about 4 of 11 such wrinkles (seeds 1001, 1002,
          # 1041; none of 1040's four): 1.2 s wagered against a 3.5-5 s re-ironing. Slides keep one pass (repass_slide_height 0): slid there and back, seed
          # 200's 4.8 mm wrinkle was still seen (5 cm of it at one end instead of 12 cm) and pressed again as after
          # one pass: 1.9 s more (docs/control.md)
          ports: {order: optimal, press_depth: 0.010, press_time: 1.2, slide_speed: 0.2, slide_overrun: 0.06,
                  repass_height: 0.0016, repass_slide_height: 0.0, history: "{history}"}
        - type: sequence
          name: pull
          memory: true
          skip_if: {key: pull_plan, op: falsy}
          children:
            - type: ExecutePull
              name: execute
              ports: {plan: "{pull_plan}", done: "{pulled}", skipped: "{pull_skipped}",
                      contacts_before: "{contacts}", contacts: "{contacts}"}
        - type: sequence
          name: iron
          memory: true
          skip_if: {key: iron_plan, op: falsy}
          children:
            - type: ExecuteIron
              name: execute
              ports: {plan: "{iron_plan}", done: "{ironed}", skipped: "{iron_skipped}", dwell_limit: 6.0,
                      contacts_before: "{contacts}", contacts: "{contacts}"}
