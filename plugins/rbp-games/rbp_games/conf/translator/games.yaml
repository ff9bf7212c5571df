# rbp-games' translator of the papers' bolts in English (rbp_games/translator.py)
plugin: games
options: {}
