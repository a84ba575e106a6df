exit_code: 0
outcome: clear
tree: trees/pull_volume.yaml
iterations: {max: 3}
truth: {pulls: {min: 1}, iron_contacts: {max: 0}}
