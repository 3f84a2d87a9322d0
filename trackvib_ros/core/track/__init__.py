"""The track twin: description, periodic (Floquet) Timoshenko model, receptances, resonances."""
