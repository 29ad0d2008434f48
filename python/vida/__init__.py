"""vida from Python: simulations, records, models and campaign databases as pandas DataFrames.

    import vida
    r = vida.simulate("configs/demo.yaml", "RSN6.AT2", gap=0.064, cor=0.49, sa=1.3)
    dt, accel = vida.read_record("RSN6.AT2")          # s, numpy array in m/s^2
    c = vida.run("configs/demo.yaml", db="demo.db", workers=2)
    c.results().head()

Every function runs the code the vida command runs, and raises the message it would print:
ValueError for bad input (the command's exit code 2), RuntimeError for a failed run.
docs/python.md is the walk-through.
"""
from ._vida import model_info, read_record, record_metadata, simulate
from ._campaign import Campaign, Variants, open, run, vida_executable

__all__ = [
    "Campaign",
    "Variants",
    "model_info",
    "open",
    "read_record",
    "record_metadata",
    "run",
    "simulate",
    "vida_executable",
]
