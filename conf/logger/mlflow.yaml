# MLflow; the default store is the SQLite file mlruns.db in the working directory (`make dashboard`)
tracking_uri: sqlite:///mlruns.db
experiment_name: rbplatform
run_name: null
