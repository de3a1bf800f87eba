armd_config: 1
extends: {file: base.yaml}
%%
extends=x.yaml
