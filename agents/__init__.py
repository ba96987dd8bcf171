"""Agents: LSPI (an SB3 algorithm), basis functions, scripted policies, the algorithm registry."""
