exit_code: 0
outcome: clear
errors_mention: mount
truth: {wrinkles_left: {max: 0}}
