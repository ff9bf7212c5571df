# the breakout fluents of rbp-games (rbp_games/fluents.py)
plugin: breakout
