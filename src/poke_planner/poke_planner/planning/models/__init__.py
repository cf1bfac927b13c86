"""informed PokeRRT's models of pokes, built once from the forward model and cached: the random-poke
data set, the strike speed map, the goal distance field and the pokes-to-go map."""
