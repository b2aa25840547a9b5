"""Labels: label pairs (:mod:`.pairs`), the dataset format (:mod:`.records`), θ and β
(:mod:`.measures`)."""
