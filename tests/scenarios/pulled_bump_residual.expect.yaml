exit_code: 0
outcome: clear
iterations: {max: 3}
pull_before_iron: true
nothing_skipped: true
truth: {bumps_left: {max: 0}, wrinkles_left: {max: 0}, pulls: {min: 2}}
