# the paper's CocktailParty bolt: exactly one drink and one snack to every person, never alcohol to a minor
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: cocktail_party
    formula: "(F drink_john & G(drink_john -> WX G !drink_john)) & (F snack_john & G(snack_john -> WX G !snack_john)) & G !(minor_john & alcohol_john) & (F drink_mary & G(drink_mary -> WX G !drink_mary)) & (F snack_mary & G(snack_mary -> WX G !snack_mary)) & G !(minor_mary & alcohol_mary)"
