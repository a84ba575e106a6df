exit_code: 0
outcome: clear
iterations: {max: 3}
truth: {wrinkles_left: {max: 0}, bumps_left: {max: 0}, iron_contacts: {max: 0}, pulls: {min: 1}}
