"""rbp-games: the restraining-bolt papers' domains — Breakout, Sapientino, CocktailParty — batched in numpy.

Each game is a core of numpy arrays over the whole batch (:mod:`rbp_games.breakout`,
:mod:`rbp_games.sapientino`, :mod:`rbp_games.cocktail`) behind one torchrl environment
(:class:`rbp_games.base.GameEnv`); the fluents (:mod:`rbp_games.fluents`) read a row view of that batch.
"""
