"""The world around ``saa_core``, in layers: ``world`` (aircraft, autopilot, guidance, sensor, geodesy) <
``encounter`` (scenario, engine, metrics) < ``mc`` (studies) < ``cli`` (the ``saa`` command, the only importer of
``reports``). ``checks`` and ``errors`` are leaves every layer may use."""
