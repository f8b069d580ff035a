# Placeholder until apps/ has the fixlag program.
