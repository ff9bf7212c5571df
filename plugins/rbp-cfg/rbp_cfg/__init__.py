"""rbp-cfg: the Baby Language of BabyAI as a lark grammar, translated to LTLf as minigrid's verifier means it.

>>> from rbplatform import plugins                                   # doctest: +SKIP
>>> cfg = plugins.load("translators", "cfg")()                        # doctest: +SKIP
>>> vocab = plugins.load("fluents", "babyai").vocabulary()            # doctest: +SKIP
>>> str(cfg.translate("open the red door, then go to a ball", vocab).formula)  # doctest: +SKIP
'F(opened_red_door & F at_ball)'
"""

from rbp_cfg.translator import CfgTranslator

__all__ = ["CfgTranslator"]
