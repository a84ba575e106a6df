exit_code: 0
outcome: clear
iterations: {max: 3}
first_iron_actions: {min: 6}
truth: {wrinkles_left: {max: 0}}
