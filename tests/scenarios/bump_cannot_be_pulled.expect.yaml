exit_code: 1
outcome: "left: 1"
iterations: {max: 3}
left_checks: [cloth_edge]
nothing_skipped: true
truth: {wrinkles_left: {max: 0}, bumps_left: {min: 1, max: 1}, pulls: {max: 0}}
