# the nlp translator plugin; options are passed to its factory
plugin: nlp
options: {}
