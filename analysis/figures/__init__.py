"""Pure figure functions: DataFrames (and snapshot arrays) in, matplotlib Figures out."""
