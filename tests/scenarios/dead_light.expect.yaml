exit_code: 1
errors_mention: light 2
truth: {iron_contacts: {max: 0}}
