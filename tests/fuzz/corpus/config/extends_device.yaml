armd_config: 1
extends: [/dev/null, []]
