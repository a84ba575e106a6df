exit_code: 1
errors_mention: e-stop
