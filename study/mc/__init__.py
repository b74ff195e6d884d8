"""Monte Carlo studies: encounter sampling, parameter arms, parallel execution, the results store and statistics.

One module per concept: ``source`` (the study-source protocol both study kinds implement, and ``StudyError``),
``distributions`` (sampling laws written in TOML), ``studyfile`` (loading and validating a sampled study file),
``encounter_study`` (a study over an encounter set), ``sampling`` (encounter geometry at CPA -> initial states),
``arms`` (parameter sweeps), ``flight`` (one encounter flown for one arm -> metrics), ``run_record`` (one finished
run), ``store`` (SQLite results), ``runner`` (Dask execution), ``stats`` (rates with confidence intervals),
``stress`` and ``variants`` (the verdicts and tables of those studies) and ``refly`` (a stored run flown again).
"""
