"""One module per ``jerkfem`` sub-command, each with ``register(subparsers)`` that adds its
parser and sets ``func`` to the function running it (returns the exit status)."""

#: the sub-command modules, in the order ``jerkfem --help`` lists them
COMMANDS = (
    "run", "check", "render", "study", "convergence", "transient", "shaker", "calibrate",
    "fit", "compare",
)  # fmt: skip
