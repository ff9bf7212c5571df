# the cfg translator plugin; options are passed to its factory
plugin: cfg
options: {}
