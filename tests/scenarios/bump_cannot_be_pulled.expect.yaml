exit_code: 1
outcome: "left: 2"
iterations: {max: 4}
left_checks: [tried, work_area]
nothing_skipped: true
truth: {wrinkles_left: {max: 0}, bumps_left: {min: 1, max: 1}, pulls: {max: 0}}
