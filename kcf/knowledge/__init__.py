"""The local knowledge repository: learned Q-tables kept by content, so a source task is learned once.

See :mod:`kcf.knowledge.store`.
"""

from kcf.knowledge.store import KnowledgeStore, StoredKnowledge, code_fingerprint, content_key

__all__ = ["KnowledgeStore", "StoredKnowledge", "code_fingerprint", "content_key"]
