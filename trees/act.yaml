# Acting on an analysis: bumps first (ironing a bump makes new wrinkles), else the wrinkles.
# Included by ironing.yaml.
format: ironing-tree/1
trees:
  Act:
    doc: Nothing to do when clear; pull the bumps if any; else iron the wrinkles.
    ports:
      analysis: {direction: in, type: any, doc: the analysis of this iteration}
      pull_count: {direction: in, type: int, default: 0, doc: bumps above the pulling threshold}
      iron_count: {direction: in, type: int, default: 0, doc: wrinkles at or above the ironing threshold}
      pull_plan: {direction: out, type: any, doc: the pulls planned}
      iron_plan: {direction: out, type: any, doc: the ironing actions planned}
      pulled: {direction: out, type: list, doc: pulls done}
      pull_skipped: {direction: out, type: list, doc: pulls the controller could not do}
      ironed: {direction: out, type: list, doc: ironing actions done}
      iron_skipped: {direction: out, type: list, doc: ironing actions the controller could not do}
    root:
      type: selector
      memory: true
      children:
        - {type: IsClear, name: clear}
        - type: sequence
          name: pull
          memory: true
          children:
            - {type: condition, name: has_bumps, check: {key: pull_count, op: ">", value: 0}}
            - {type: PlanPulls, name: plan}
            - type: ExecutePull
              name: execute
              ports: {plan: "{pull_plan}", done: "{pulled}", skipped: "{pull_skipped}"}
        - type: sequence
          name: iron
          memory: true
          children:
            - {type: condition, name: has_wrinkles, check: {key: iron_count, op: ">", value: 0}}
            - {type: PlanIroning, name: plan, ports: {order: optimal, press_depth: 0.010, press_time: 2.0}}
            - type: ExecuteIron
              name: execute
              ports: {plan: "{iron_plan}", done: "{ironed}", skipped: "{iron_skipped}", dwell_limit: 6.0}
