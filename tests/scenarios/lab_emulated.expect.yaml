exit_code: 0
outcome: clear
hardware: lab_emulated
# 3 iterations with the combined image's classifier; the shipped one (SIFT of both images) reports what a
# 1.2 s press leaves of the 3 mm wrinkle (0.18 mm, cleared for the world) once and irons it in a fourth
# (docs/perception.md, "Shipped for the mission")
iterations: {max: 4}
pull_before_iron: true
truth: {wrinkles_left: {max: 0}, bumps_left: {max: 0}, pulls: {min: 1}}
