"""explicable: explicable and predictable robot task plans.

Learn how people label plans (a linear-chain CRF over plan features), score a plan's
explicability and predictability, select among candidate plans and synthesize explicable
plans with FF-EXPD.
"""

__version__ = "0.1.0"
