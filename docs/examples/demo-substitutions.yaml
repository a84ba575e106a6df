# Stand-ins for trees/demo.yaml (docs/trees.md, "Substituting nodes"):
#   ironing run trees/demo.yaml --fast --substitutions docs/examples/demo-substitutions.yaml
format: ironing-substitutions/1
substitute:
  main/iteration/scan/capture_all/capture: Succeed        # a bare type
  "main/*/press": {type: Wait, ports: {seconds: 0.1}}     # any node, as in a tree file
