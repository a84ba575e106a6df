exit_code: 0
outcome: clear
iterations: {max: 3}
truth: {bumps_left: {max: 0}, pulls: {min: 1}, iron_contacts: {max: 0}}
