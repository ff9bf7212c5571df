# rbp-example's corridor (its `corridor` env plugin): a fast, tiny environment for smoke runs.
# Shipped by this plugin (rbp_example/conf), found by rbp-train with no flag: rbp-train env=corridor ...
plugin: corridor
id: corridor-8
num_envs: 8
options: {}
