exit_code: 0
outcome: clear
iterations: {max: 3}
action_kinds: [static]
truth: {wrinkles_left: {max: 0}, pulls: {max: 0}}
