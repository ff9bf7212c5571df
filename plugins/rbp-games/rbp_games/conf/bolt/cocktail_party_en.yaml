# cocktail_party in English
reward_mode: on_accept
reward: 1.0
violation: 0.0
terminate_on_violation: true
shaping_base: terminal
count_possible: true
specs:
  - name: cocktail_party_en
    sentence: "serve exactly one drink and one snack to every person, and never serve alcohol to a minor"
