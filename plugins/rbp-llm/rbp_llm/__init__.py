"""rbp-llm: the ``llm`` translator, LIMP's two stages through any OpenAI-compatible server.

See docs/translators-llm.md.
"""
