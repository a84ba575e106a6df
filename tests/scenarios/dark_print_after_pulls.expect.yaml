exit_code: 0
outcome: clear
pull_before_iron: true
truth: {wrinkles_left: {max: 0}, bumps_left: {max: 0}, pulls: {min: 1}}
