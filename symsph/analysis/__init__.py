"""What users ask of one discretisation: its dispersion relation and orders
(:mod:`~symsph.analysis.dispersion`) and its stability and time step
(:mod:`~symsph.analysis.stability`)."""
