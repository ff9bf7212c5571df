"""rbp-lambda: English -> LTLf through a typed λ-calculus lexicon, a CCG chart parser and β-reduction."""

from rbp_lambda.translator import LambdaTranslator

__all__ = ["LambdaTranslator"]
