armd_config: 1
extends: [missing_base.yaml]
run: {name: x}
