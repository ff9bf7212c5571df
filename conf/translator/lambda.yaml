# the lambda translator plugin; options are passed to its factory
plugin: lambda
options: {}
