"""Static figures (PNG) with matplotlib's Agg backend.

Each module draws one family of figures from result objects; matplotlib is imported
inside the functions, so importing railmodal never imports a plotting backend.
"""
