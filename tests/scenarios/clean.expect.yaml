exit_code: 0
outcome: clear
iterations: {max: 1}
truth: {iron_contacts: {max: 0}, pulls: {max: 0}}
