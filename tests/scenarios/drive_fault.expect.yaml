# The CiA 402 driver resets a drive fault once by itself (the profile allows it): the mission goes on.
exit_code: 0
outcome: clear
truth: {wrinkles_left: {max: 0}}
