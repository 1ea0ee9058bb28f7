pub struct Scene;
pub struct SceneError;
