# the cocktail_party fluents of rbp-games (rbp_games/fluents.py)
plugin: cocktail_party
