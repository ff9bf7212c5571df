# the corridor fluents of rbp-example (at_<colour>, at_end)
plugin: corridor
