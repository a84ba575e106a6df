# The e-stop ends the mission (exit 3); the operator's reset after the release lifts the iron.
exit_code: 3
errors_mention: e-stop
operator: [reset]
