# the sapientino fluents of rbp-games (rbp_games/fluents.py)
plugin: sapientino
