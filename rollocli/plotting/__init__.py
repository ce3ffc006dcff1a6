"""Pictures. The only package that imports matplotlib (always with the Agg backend).

Import the submodules (``rollocli.plotting.step``, ``rollocli.plotting.analysis``) only when a
picture is asked for, so that commands without ``--plot``/``--out`` never load matplotlib.
"""
