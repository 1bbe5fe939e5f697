"""The lesson's further topics: engineering checks (07), the admissible set (10), persistent excitation
(11) and what the theorem does not promise (12)."""
