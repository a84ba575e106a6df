exit_code: 0
outcome: clear
iterations: {max: 3}
truth: {wrinkles_left: {max: 0}}
