# the fluent extractors of the BabyAI plugin (at_*, carrying_*, open_*, picked_up_*, ...)
plugin: babyai
