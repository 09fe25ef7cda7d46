"""Figures (matplotlib is imported only inside this package).

Every function takes data already computed by the library and returns or saves a
matplotlib Figure; none of them computes anything a user might want as a number.
"""
