create-concepts
