exit_code: 0
outcome: clear
iterations: {max: 3}
action_kinds: [slide]
first_iron_actions: {min: 2}
truth: {wrinkles_left: {max: 0}}
