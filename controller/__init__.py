"""The paper's network controller: noisy linear threshold units, normal and veto links."""
