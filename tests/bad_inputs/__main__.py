"""``python -m tests.bad_inputs``: the corpus's tally (the issue's figures)."""

from tests.bad_inputs.run import tally

c = tally()
print(f"{sum(c.values())} bad inputs: " + ", ".join(f"{k} {v}" for k, v in sorted(c.items())))
