exit_code: 0
outcome: clear
truth: {wrinkles_left: {max: 0}}
