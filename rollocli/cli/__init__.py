"""Click commands: parse, build the concrete objects, call the core, print and exit.

Nothing imports ``rollocli.cli``; it imports everything.
"""
