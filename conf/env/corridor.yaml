# the template plugin's corridor (rbp-example): a fast, tiny environment for smoke runs
plugin: corridor
id: corridor-8
num_envs: 8
options: {}
