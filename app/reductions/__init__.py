"""Pure numerics of camcal's reductions: numpy only, no web or database code.

Every public function documents its formula, its units and its source. Inputs and outputs
are plain dataclasses or numpy arrays whose field names carry their units.
"""
