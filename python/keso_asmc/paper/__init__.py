"""Section IV of Lao & Chen (2024), reproduced by co-simulating the project's FMUs with fmpy.

    python -m keso_asmc.paper {observers,switching,closed-loop,startup,all,scenarios,pid-tune} [--out DIR]
"""
