"""rbp-cfg: the Baby Language of BabyAI as a lark grammar, translated to LTLf as minigrid's verifier means it.

>>> from rbplatform import plugins
>>> cfg = plugins.load("translators", "cfg")()
>>> vocab = plugins.load("fluents", "babyai").vocabulary()
>>> str(cfg.translate("open the red door, then go to a ball", vocab).formula)
'F(opened_red_door & F at_ball)'
"""

from rbp_cfg.translator import CfgTranslator

__all__ = ["CfgTranslator"]
