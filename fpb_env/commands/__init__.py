"""The ``fpb-env`` commands that live in the package (``reproduce table2``, ``reproduce figures``).

:mod:`fpb_env.cli` dispatches to each command's ``main(argv)``; ``scripts/`` holds thin wrappers.
:mod:`fpb_env.commands.outputs` checks the inputs and output paths before anything is computed.
Nothing here is imported by ``import fpb_env``; matplotlib is imported only inside the figures.
"""
