exit_code: 1
outcome: "left: 1"
hardware: hardware/far_robot.yaml
truth: {wrinkles_left: {max: 1, min: 1}}
