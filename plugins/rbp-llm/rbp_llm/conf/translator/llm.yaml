# rbp-llm: LIMP's two-stage translation through an OpenAI-compatible server (docs/translators-llm.md).
# Start one first, e.g. `python -m rbp_llm.serve --model "$(python -m rbp_llm.models smollm2)"`.
plugin: llm
options:
  base_url: http://127.0.0.1:8080/v1
  model: local
  api_key_env: null     # the NAME of an environment variable holding the key (never the key itself)
  examples: [babyai]    # example pools: "babyai" (shipped) or JSONL files of {nl, ltl}
  k: 5                  # examples retrieved per sentence by embedding similarity (LIMP: 10)
  samples: 3            # answers voted by DFA language; the first is greedy
  temperature: 0.7      # of the samples after the first
  min_agreement: 0.0    # below this share of votes for the likeliest reading: an error, not a guess
  seed: 0
  stages: 2             # 1: straight to the domain's propositions
  constraint: gbnf      # gbnf (llama.cpp), json_schema (vLLM, OpenAI, Ollama), none
  repair_rounds: 2      # invalid answers quoted back to the model
  max_tokens: 96
  timeout: 60
  retries: 3
